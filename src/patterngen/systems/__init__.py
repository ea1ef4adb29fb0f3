"""Built-in physical systems of the paper and scalable test systems."""
