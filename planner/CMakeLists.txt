# capsule::planner (see README, "Architecture"). Sources are added as the module grows.
