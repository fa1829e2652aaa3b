"""Cell and scenario files: YAML validated at load by the models in :mod:`.cell`."""
