"""Robot descriptions as data and the model files generated from them (Menagerie style)."""

__all__: list[str] = []
