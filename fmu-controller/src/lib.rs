//! RolloverController (skeleton; being written).
