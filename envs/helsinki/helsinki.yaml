# uavplan world from-map buildings.geojson --center 60.1716,24.9443 --radius 450
name: helsinki centre (OSM)
origin: {lat: 60.1716, lon: 24.9443, alt_amsl: 10.0}
bounds:
  min: [-450.0, -450.0, 0.0]
  max: [450.0, 450.0, 40.0]
start: [-430.0, -400.0, 6.0]
goal: [440.0, 440.0, 6.0]
safety_margin: 2.0
buildings: {file: buildings.geojson, level_height: 3.0, default_height: 10.0}
