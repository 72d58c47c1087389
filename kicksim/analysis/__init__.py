"""Reports and plots: they read results and decisions, they never run simulations."""
