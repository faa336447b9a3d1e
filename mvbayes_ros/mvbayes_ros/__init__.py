"""mvbayes_ros: multi-camera multi-person 3D pose tracking (Kwon, Tanke and Gall, ACCV 2020)."""
