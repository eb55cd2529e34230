//! The positioning loop over `vgr-hal`: cameras → vision → hybrid positioner → arm,
//! and the calibration routine that records and fits both computed kinematics.
