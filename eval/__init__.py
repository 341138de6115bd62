"""Benchmark loaders, goal conditions and metrics (installed as ``eif_agent.eval``)."""
