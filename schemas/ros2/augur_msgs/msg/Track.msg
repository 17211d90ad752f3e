# One tracked agent in one sensor frame. Units: m, m/s, in the frame of the enclosing header.
uint64 agent_id      # stable while the tracker keeps the track; a new id is a new track
float64 x
float64 y
float64 vx
float64 vy
float64[16] covariance  # 4x4 row-major over (x, y, vx, vy)
