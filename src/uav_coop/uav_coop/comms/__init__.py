"""Communication between vehicles (seed 000 §3): channel models and their statistics."""
