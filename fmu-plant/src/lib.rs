//! TruckPlant (skeleton; being written).
