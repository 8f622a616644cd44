"""The built-in kinmix plugins.

Each module holds one plugin (the quantities: one family) and is registered in
``pyproject.toml`` under the same entry-point groups a third-party package would use.
"""
