//! The payload: a point mass that is held by a UAV, rests on a surface, or falls.
//! OWNER: flight helper (the attach/"mass switch" geometry); the mission uses it.
