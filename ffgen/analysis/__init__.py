"""Evidence that a controller works: simulation, frequency evaluation, metrics, LQG feedback,
precision of the emitted arithmetic."""
