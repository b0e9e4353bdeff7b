"""The stage chain of the fibration: base stage, fiber lift, workspace lattice, incremental updates
and the certificates read off it. Imports only the core."""
