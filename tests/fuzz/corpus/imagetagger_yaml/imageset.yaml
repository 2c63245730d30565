images:
  img_0001.png:
    width: 640
    height: 480
    annotations:
      - type: ball
        in: true
        blurred: false
        concealed: false
        vector: [[10, 20], [30, 40]]
      - type: goalpost
        in: true
        blurred: true
        concealed: false
        vector: [[100, 50], [110, 50], [112, 200], [98, 201]]
  img_0002.png:
    width: 640
    height: 480
    annotations:
      - type: ball
        in: false
