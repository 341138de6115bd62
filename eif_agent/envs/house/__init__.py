"""The embedded household simulator: 2.5D houses with AI2-THOR semantics."""
