# capsule::firmware_bridge (see README, "Architecture"). Sources are added as the module grows.
