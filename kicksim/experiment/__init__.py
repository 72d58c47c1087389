"""The experiment engine: config schema and validation, sweeps, seeding, runner, store, stats."""
