"""Infrastructure: who may drive (access), SQLite storage, JSON-safe values."""
