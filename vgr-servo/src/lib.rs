//! PD image-based visual servoing with gain scheduling, and the hybrid
//! positioner: one computed-kinematics move, then servoing (thesis §4.2, §4.3).
//!
//! Pure: measurement in, command out.
