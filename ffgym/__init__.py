"""ffgym: a Gymnasium environment and benchmark for learning feedforward control of robots."""

__version__ = "0.1.0"
