"""The pieces of `umpcosim sweep` (umpcosim.sweep runs them; its docstring says which is where)."""
