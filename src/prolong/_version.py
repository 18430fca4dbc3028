__version__ = "0.1.0"
SCHEMA_VERSION = 2  # the format of the results files (prolong.app.records; CHANGELOG.md)
