//! Image-based two-finger grasp planning (thesis §5): a quadtree sampler over
//! a `vgr_vision::BoundaryImage`, a fitness function, the opposite-contact
//! binary search and a gripper collision window.
