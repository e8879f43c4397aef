"""The exported-weights format: a folder of safetensors files indexed by a record that holds
each file's SHA-256, read here so that every loader of the package (the Language-Grasp
checkpoint reader, the appearance network's) takes an exported folder without importing the
export tooling of `vlgrasp.weights`."""
