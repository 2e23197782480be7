//! The hierarchical controller of the course report (section 3.1).
//! OWNER: flight helper.
