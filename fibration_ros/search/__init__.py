"""The search for an answer in joint space: answer search, goal sampler, bidirectional tree,
reduced-space A*, path repair, the search's checker and its compiled kernel. Imports the stages
and the core."""
