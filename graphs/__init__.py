"""LangGraph state, nodes and builders (installed as ``eif_agent.graphs``).

The planner/controller graph arrives with the agent issue.
"""
