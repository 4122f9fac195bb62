"""The mechanism file format: the schema (pydantic models of the YAML), safe reading, expressions, units, dimensions and the shipped files."""
