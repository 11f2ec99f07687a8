"""The dexterous seed's grasp data set (docs/dexterous_data.md): procedural objects annotated by
approach-based sampling with five taxonomies, hold-tested in MuJoCo, registered to partial views."""
