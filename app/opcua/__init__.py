"""OPC UA: the live crane as a server, the virtual PLC, and a crane behind OPC UA."""
