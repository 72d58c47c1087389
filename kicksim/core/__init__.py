"""Pure core: geometry, field, statistics. Imports no physics engine."""
