"""Input-Shaped System Identification: camera model and modal estimators."""
