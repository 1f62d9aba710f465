"""What the tracking tasks (line, path) share: settings, sensors, terms."""
