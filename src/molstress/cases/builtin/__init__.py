"""Built-in case files (TOML), read through importlib.resources."""
