# The paper's test room (7.5 x 7.5 m, 0.1 m per cell): tables, chairs and cabinets, four
# ceiling-corner anchors, one door in the south wall. Rendered to lab.yaml + lab.pgm +
# lab.nav.yaml by `Layout.load("maps/lab/layout.yaml").save("maps/lab", "lab")` (maps/README.md).
# The paper's five survey points (0.5,0.5) (2.5,1.5) (3.75,3.75) (1.5,5.0) (5.0,2.0) are kept free.
name: lab
size_m: [7.5, 7.5]
resolution_m: 0.1
origin: [0.0, 0.0]
outer_wall_m: 0.1
walls: []
doors:
  - [0.6, 0.0, 1.5, 0.1]          # 0.9 m door in the south wall
furniture:
  - {name: cabinet_west, kind: cabinet, rect: [0.1, 3.0, 0.6, 4.6], movable: false}
  - {name: cabinet_north, kind: cabinet, rect: [5.0, 6.9, 7.4, 7.4], movable: false}
  - {name: cabinet_east, kind: cabinet, rect: [6.9, 0.6, 7.4, 2.0], movable: false}
  - {name: table_1, kind: table, rect: [1.8, 2.3, 3.4, 3.1], movable: true}
  - {name: chair_1, kind: chair, rect: [2.4, 3.2, 2.9, 3.7], movable: true}
  - {name: table_2, kind: table, rect: [4.6, 3.6, 6.2, 4.4], movable: true}
  - {name: chair_2, kind: chair, rect: [5.2, 4.5, 5.7, 5.0], movable: true}
  - {name: desk, kind: table, rect: [2.0, 5.2, 3.6, 6.0], movable: false}
  - {name: chair_3, kind: chair, rect: [2.6, 4.6, 3.1, 5.1], movable: true}
doorway: {x: 1.05, y: 0.6}
destinations:
  - {name: door, x: 1.05, y: 0.6, spoken: {en: the door, vi: cửa ra vào}}
  - {name: desk, x: 2.8, y: 6.6, spoken: {en: the desk, vi: bàn làm việc}}
  - {name: cabinet, x: 1.2, y: 3.8, spoken: {en: the filing cabinet, vi: tủ hồ sơ}}
  - {name: meeting_table, x: 5.4, y: 2.6, spoken: {en: the meeting table, vi: bàn họp}}
  - {name: window, x: 6.6, y: 5.5, spoken: {en: the window, vi: cửa sổ}}
anchors:
  - {id: A1, x: 0.0, y: 0.0, z: 2.4}
  - {id: A2, x: 7.5, y: 0.0, z: 2.4}
  - {id: A3, x: 7.5, y: 7.5, z: 2.4}
  - {id: A4, x: 0.0, y: 7.5, z: 2.4}
