"""Episode building blocks and loops: walking, perception, localization, opponent memory, trials."""
