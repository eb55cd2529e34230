//! A simulated vision-guided robot cell implementing the `vgr-hal` traits:
//! an eye-in-hand camera, a side camera, a 4-DOF arm, a parallel-jaw gripper,
//! a table scene and the thesis' parts library.
