//! Online payload-mass estimators behind one interface.
//! OWNER: flight helper.
