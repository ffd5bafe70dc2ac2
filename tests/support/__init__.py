"""Code only the tests use: reference implementations (oracles), shared poses, the headless browser."""
