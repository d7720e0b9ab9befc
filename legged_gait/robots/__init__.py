"""Robot descriptions: constants that must agree with the MJCF files under resources/robots/."""
