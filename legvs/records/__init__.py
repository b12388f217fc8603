"""What runs leave on disk: record folders (locks, atomic writes), tables, signals."""
