//! Path planners: the paper's RRT, RRT-Connect, RRT*, shortcutting.
//! OWNER: planning helper.
