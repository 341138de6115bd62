"""Prompt templates, one text file per role (installed as ``eif_agent.prompts``)."""
