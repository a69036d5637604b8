# capsule::dynamics (see README, "Architecture"). Sources are added as the module grows.
