# A crossing of the ridge north-west of the Jacksboro fault (Tennessee) on a real 3″ DEM:
# from the lowland in the south-east over the crest (about 900 m AMSL) to the north-west.
# The DEM is matplotlib's sample jacksboro_fault_dem.npz, converted by scripts/jacksboro_dem.py
# (its provenance and what was checked are there). z is metres above origin.alt_amsl.
name: jacksboro
origin: {lat: 36.56, lon: -84.25, alt_amsl: 400.0}
terrain: {file: jacksboro_3s.npz}
terrain_clearance: 30.0
bounds: {min: [-3000, -2000, -150], max: [3000, 2000, 800]}
start: [2500, -1500, 0]
goal: [-2500, 1500, 0]
start_agl: 40.0
goal_agl: 40.0
