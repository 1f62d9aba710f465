"""The model as code for other places: the C99 header
(:mod:`~diffdrive_gym.export.model_header`)."""
