"""What a user touches besides the Python API: plots (matplotlib, imported
lazily) and the ``aerotether`` command line."""
