"""ergodic."""
