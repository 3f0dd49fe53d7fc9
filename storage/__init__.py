"""Files and databases: the only code that knows SQL, blobs and file layouts."""
