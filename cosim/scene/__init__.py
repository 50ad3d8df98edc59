"""The static and moving geometry a world is made of: polylines, the track read from the
SUMO net, lane lines and plans, courses, the border grid, rays, collisions, shapes."""
