//! The sorting cell of thesis §8.3: find, position, plan, grasp, classify, place.
