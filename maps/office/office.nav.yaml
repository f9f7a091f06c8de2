# uwbnav map sidecar: destinations and anchors (see maps/README.md)
destinations:
- name: entrance
  x: 1.5
  y: 0.7
  spoken:
    en: the entrance
    vi: lối vào
- name: meeting_room
  x: 10.3
  y: 7.5
  spoken:
    en: the meeting room
    vi: phòng họp
- name: kitchen
  x: 12.4
  y: 1.6
  spoken:
    en: the kitchen
    vi: bếp
- name: printer
  x: 8.9
  y: 1.3
  spoken:
    en: the printer
    vi: máy in
- name: sofa
  x: 1.7
  y: 8.9
  spoken:
    en: the sofa
    vi: ghế sofa
- name: desk
  x: 4.6
  y: 3.5
  spoken:
    en: your desk
    vi: bàn của bạn
anchors:
- id: A1
  x: 0.0
  y: 0.0
  z: 2.6
- id: A2
  x: 7.0
  y: 0.0
  z: 2.6
- id: A3
  x: 14.0
  y: 0.0
  z: 2.6
- id: A4
  x: 14.0
  y: 10.0
  z: 2.6
- id: A5
  x: 7.0
  y: 10.0
  z: 2.6
- id: A6
  x: 0.0
  y: 10.0
  z: 2.6
doorway:
  x: 1.5
  y: 0.7
