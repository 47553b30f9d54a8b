//! Placeholder: controllers by name (the lead writes it once the controllers land).
