"""Video files: the content-addressed store, the one serving format and the encoder that writes it, the re-encoding
of imported videos, MP4 boxes, fitted copies and posters. No SQL: callers pass the store's rows in."""
