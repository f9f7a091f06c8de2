# uwbnav map sidecar: destinations and anchors (see maps/README.md)
destinations:
- name: entrance
  x: 13.3
  y: 1.0
  spoken:
    en: the main entrance
    vi: lối vào chính
- name: reception
  x: 34.2
  y: 22.8
  spoken:
    en: the reception desk
    vi: quầy lễ tân
- name: pharmacy
  x: 13.3
  y: 26.7
  spoken:
    en: the pharmacy
    vi: nhà thuốc
- name: radiology
  x: 36.5
  y: 17.2
  spoken:
    en: radiology
    vi: khoa chẩn đoán hình ảnh
- name: laboratory
  x: 17.3
  y: 33.9
  spoken:
    en: the laboratory
    vi: phòng xét nghiệm
- name: cafeteria
  x: 22.1
  y: 6.1
  spoken:
    en: the cafeteria
    vi: căng tin
- name: restroom
  x: 26.7
  y: 13.3
  spoken:
    en: the restroom
    vi: nhà vệ sinh
- name: ward_a
  x: 38.0
  y: 22.8
  spoken:
    en: ward A
    vi: khu điều trị A
- name: ward_b
  x: 34.8
  y: 6.1
  spoken:
    en: ward B
    vi: khu điều trị B
anchors:
- id: A1
  x: 0.0
  y: 0.0
  z: 2.8
- id: A2
  x: 13.33
  y: 0.0
  z: 2.8
- id: A3
  x: 26.67
  y: 0.0
  z: 2.8
- id: A4
  x: 40.0
  y: 0.0
  z: 2.8
- id: A5
  x: 0.0
  y: 13.33
  z: 2.8
- id: A6
  x: 13.33
  y: 13.33
  z: 2.8
- id: A7
  x: 26.67
  y: 13.33
  z: 2.8
- id: A8
  x: 40.0
  y: 13.33
  z: 2.8
- id: A9
  x: 0.0
  y: 26.67
  z: 2.8
- id: A10
  x: 13.33
  y: 26.67
  z: 2.8
- id: A11
  x: 26.67
  y: 26.67
  z: 2.8
- id: A12
  x: 40.0
  y: 26.67
  z: 2.8
- id: A13
  x: 0.0
  y: 40.0
  z: 2.8
- id: A14
  x: 13.33
  y: 40.0
  z: 2.8
- id: A15
  x: 26.67
  y: 40.0
  z: 2.8
- id: A16
  x: 40.0
  y: 40.0
  z: 2.8
doorway:
  x: 13.3
  y: 1.0
