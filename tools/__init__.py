"""LangChain tools over one agent session (installed as ``eif_agent.tools``).

The toolkit arrives with the agent issue; this subpackage exists now so the
installed layout (``eif_agent.tools``) is fixed from the first release.
"""
