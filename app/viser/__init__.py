"""The viser side: 3D scene and the Drive, Design, Study and Identify panels."""
