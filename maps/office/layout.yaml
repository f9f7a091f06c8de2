# A small open-plan office (14 x 10 m), drawn after guidance was tuned on lab and clinic, to
# measure it on a building it was not tuned for: desk rows, a meeting room
# with a 1.0 m door, a kitchenette, a printer, a column; six wall anchors (z 2.6 m). Rendered to
# office.yaml + office.pgm + office.nav.yaml by
# `Layout.load("maps/office/layout.yaml").save("maps/office", "office")` (maps/README.md).
name: office
size_m: [14.0, 10.0]
resolution_m: 0.1
origin: [0.0, 0.0]
outer_wall_m: 0.1
walls:
  - [9.4, 6.0, 9.55, 9.9]
  - [9.4, 5.9, 13.9, 6.05]
doors:
  - [1.0, 0.0, 2.0, 0.1]
  - [9.35, 7.0, 9.6, 8.0]
furniture:
  - {name: desk_row_1, kind: desk, rect: [3.0, 2.0, 6.2, 2.8], movable: false}
  - {name: chair_1a, kind: chair, rect: [3.5, 1.4, 4.0, 1.9], movable: true}
  - {name: chair_1b, kind: chair, rect: [5.1, 1.4, 5.6, 1.9], movable: true}
  - {name: desk_row_2, kind: desk, rect: [3.0, 4.2, 6.2, 5.0], movable: false}
  - {name: chair_2a, kind: chair, rect: [3.5, 5.1, 4.0, 5.6], movable: true}
  - {name: chair_2b, kind: chair, rect: [5.1, 5.1, 5.6, 5.6], movable: true}
  - {name: desk_row_3, kind: desk, rect: [3.0, 7.4, 6.2, 8.2], movable: false}
  - {name: chair_3a, kind: chair, rect: [3.5, 6.8, 4.0, 7.3], movable: true}
  - {name: chair_3b, kind: chair, rect: [5.1, 6.8, 5.6, 7.3], movable: true}
  - {name: column, kind: cabinet, rect: [7.8, 4.4, 8.2, 4.8], movable: false}
  - {name: meeting_table, kind: table, rect: [10.8, 7.2, 12.8, 8.6], movable: false}
  - {name: counter, kind: cabinet, rect: [13.2, 0.1, 13.9, 3.0], movable: false}
  - {name: fridge, kind: cabinet, rect: [13.2, 3.0, 13.9, 3.7], movable: false}
  - {name: printer, kind: cabinet, rect: [8.5, 0.1, 9.3, 0.7], movable: false}
  - {name: sofa, kind: sofa, rect: [0.1, 8.0, 1.0, 9.8], movable: false}
  - {name: shelf, kind: shelf, rect: [0.1, 3.0, 0.5, 6.0], movable: false}
doorway: {x: 1.5, y: 0.7}
destinations:
  - {name: entrance, x: 1.5, y: 0.7, spoken: {en: the entrance, vi: lối vào}}
  - {name: meeting_room, x: 10.3, y: 7.5, spoken: {en: the meeting room, vi: phòng họp}}
  - {name: kitchen, x: 12.4, y: 1.6, spoken: {en: the kitchen, vi: bếp}}
  - {name: printer, x: 8.9, y: 1.3, spoken: {en: the printer, vi: máy in}}
  - {name: sofa, x: 1.7, y: 8.9, spoken: {en: the sofa, vi: ghế sofa}}
  - {name: desk, x: 4.6, y: 3.5, spoken: {en: your desk, vi: bàn của bạn}}
anchors:
  - {id: A1, x: 0.0, y: 0.0, z: 2.6}
  - {id: A2, x: 7.0, y: 0.0, z: 2.6}
  - {id: A3, x: 14.0, y: 0.0, z: 2.6}
  - {id: A4, x: 14.0, y: 10.0, z: 2.6}
  - {id: A5, x: 7.0, y: 10.0, z: 2.6}
  - {id: A6, x: 0.0, y: 10.0, z: 2.6}
