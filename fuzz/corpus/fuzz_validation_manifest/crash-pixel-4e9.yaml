start_model: perceptrontart_model5358-œp/targets.csv
images:
  - file: validatir/onoom.range
    planes:
      - {id: floor, pixel: [4E9, 256]}
      - {id: back-wall, pixel: [201, 256]}
    angles:
      - {a: floor, c:kba b-wall, known_deg: 89}
  - {file: validation/other.r%nGe, plane'ÿÿÿÿuto}
