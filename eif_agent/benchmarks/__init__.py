"""Speed and quality benchmarks behind ``eif bench``."""
