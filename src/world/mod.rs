//! The world the UAVs fly in: bounds, static and moving obstacles, collision queries.
//! OWNER: planning helper.
