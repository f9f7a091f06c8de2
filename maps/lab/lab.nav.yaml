# uwbnav map sidecar: destinations and anchors (see maps/README.md)
destinations:
- name: door
  x: 1.05
  y: 0.6
  spoken:
    en: the door
    vi: cửa ra vào
- name: desk
  x: 2.8
  y: 6.6
  spoken:
    en: the desk
    vi: bàn làm việc
- name: cabinet
  x: 1.2
  y: 3.8
  spoken:
    en: the filing cabinet
    vi: tủ hồ sơ
- name: meeting_table
  x: 5.4
  y: 2.6
  spoken:
    en: the meeting table
    vi: bàn họp
- name: window
  x: 6.6
  y: 5.5
  spoken:
    en: the window
    vi: cửa sổ
anchors:
- id: A1
  x: 0.0
  y: 0.0
  z: 2.4
- id: A2
  x: 7.5
  y: 0.0
  z: 2.4
- id: A3
  x: 7.5
  y: 7.5
  z: 2.4
- id: A4
  x: 0.0
  y: 7.5
  z: 2.4
doorway:
  x: 1.05
  y: 0.6
