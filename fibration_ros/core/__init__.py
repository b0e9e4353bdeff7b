"""The core: scene and scenario format, results, kinematics, joint space, geometry and exact
predicates, verification, time parameterization, URDF arms. Imports nothing else of the package."""
