# uwbnav layout 'clinic': rendered to the map files by Layout.save (maps/README.md)
name: clinic
size_m:
- 40
- 40
resolution_m: 0.1
origin:
- 0.0
- 0.0
outer_wall_m: 0.2
walls:
- - 0.1
  - 0.1
  - 12.100000000000001
  - 0.30000000000000004
- - 0.1
  - 11.900000000000002
  - 12.100000000000001
  - 12.100000000000001
- - 0.1
  - 0.1
  - 0.30000000000000004
  - 12.100000000000001
- - 11.900000000000002
  - 0.1
  - 12.100000000000001
  - 12.100000000000001
- - 3.8
  - 0.1
  - 4.0
  - 12.100000000000001
- - 7.9
  - 0.1
  - 8.1
  - 12.100000000000001
- - 0.1
  - 14.5
  - 12.100000000000001
  - 14.7
- - 0.1
  - 25.3
  - 12.100000000000001
  - 25.5
- - 0.1
  - 14.5
  - 0.30000000000000004
  - 25.5
- - 11.900000000000002
  - 14.5
  - 12.100000000000001
  - 25.5
- - 0.1
  - 19.9
  - 12.100000000000001
  - 20.1
- - 3.6
  - 14.5
  - 3.8000000000000003
  - 20.0
- - 5.300000000000001
  - 20.0
  - 5.5
  - 25.5
- - 0.1
  - 27.9
  - 12.100000000000001
  - 28.099999999999998
- - 0.1
  - 39.699999999999996
  - 12.100000000000001
  - 39.9
- - 0.1
  - 27.9
  - 0.30000000000000004
  - 39.9
- - 11.900000000000002
  - 27.9
  - 12.100000000000001
  - 39.9
- - 4.9
  - 27.9
  - 5.1
  - 39.9
- - 8.9
  - 27.9
  - 9.1
  - 39.9
- - 14.5
  - 0.1
  - 25.5
  - 0.30000000000000004
- - 14.5
  - 11.900000000000002
  - 25.5
  - 12.100000000000001
- - 14.5
  - 0.1
  - 14.7
  - 12.100000000000001
- - 25.3
  - 0.1
  - 25.5
  - 12.100000000000001
- - 18.5
  - 0.1
  - 18.700000000000003
  - 12.100000000000001
- - 14.5
  - 14.5
  - 25.5
  - 14.7
- - 14.5
  - 25.3
  - 25.5
  - 25.5
- - 14.5
  - 14.5
  - 14.7
  - 25.5
- - 25.3
  - 14.5
  - 25.5
  - 25.5
- - 14.5
  - 19.9
  - 25.5
  - 20.1
- - 20.0
  - 14.5
  - 20.200000000000003
  - 20.0
- - 18.2
  - 20.0
  - 18.400000000000002
  - 25.5
- - 14.5
  - 27.9
  - 25.5
  - 28.099999999999998
- - 14.5
  - 39.699999999999996
  - 25.5
  - 39.9
- - 14.5
  - 27.9
  - 14.7
  - 39.9
- - 25.3
  - 27.9
  - 25.5
  - 39.9
- - 20.0
  - 27.9
  - 20.200000000000003
  - 39.9
- - 27.9
  - 0.1
  - 39.9
  - 0.30000000000000004
- - 27.9
  - 11.900000000000002
  - 39.9
  - 12.100000000000001
- - 27.9
  - 0.1
  - 28.099999999999998
  - 12.100000000000001
- - 39.699999999999996
  - 0.1
  - 39.9
  - 12.100000000000001
- - 32.6
  - 0.1
  - 32.800000000000004
  - 12.100000000000001
- - 36.699999999999996
  - 0.1
  - 36.9
  - 12.100000000000001
- - 27.9
  - 14.5
  - 39.9
  - 14.7
- - 27.9
  - 25.3
  - 39.9
  - 25.5
- - 27.9
  - 14.5
  - 28.099999999999998
  - 25.5
- - 39.699999999999996
  - 14.5
  - 39.9
  - 25.5
- - 27.9
  - 19.9
  - 39.9
  - 20.1
- - 33.0
  - 14.5
  - 33.2
  - 20.0
- - 32.3
  - 20.0
  - 32.5
  - 25.5
- - 35.9
  - 20.0
  - 36.1
  - 25.5
- - 27.9
  - 27.9
  - 39.9
  - 28.099999999999998
- - 27.9
  - 39.699999999999996
  - 39.9
  - 39.9
- - 27.9
  - 27.9
  - 28.099999999999998
  - 39.9
- - 39.699999999999996
  - 27.9
  - 39.9
  - 39.9
- - 32.6
  - 27.9
  - 32.800000000000004
  - 39.9
doors:
- - 1.9
  - 11.890000000000002
  - 3.0999999999999996
  - 12.110000000000001
- - 5.3
  - 11.890000000000002
  - 6.5
  - 12.110000000000001
- - 9.9
  - 11.890000000000002
  - 11.1
  - 12.110000000000001
- - 1.7
  - 14.49
  - 2.9
  - 14.709999999999999
- - 4.3
  - 14.49
  - 5.5
  - 14.709999999999999
- - 1.4
  - 25.29
  - 2.5999999999999996
  - 25.51
- - 6.1
  - 25.29
  - 7.3
  - 25.51
- - 3.0
  - 27.889999999999997
  - 4.2
  - 28.11
- - 6.3
  - 27.889999999999997
  - 7.5
  - 28.11
- - 9.9
  - 27.889999999999997
  - 11.1
  - 28.11
- - 15.5
  - 11.890000000000002
  - 16.7
  - 12.110000000000001
- - 20.5
  - 11.890000000000002
  - 21.7
  - 12.110000000000001
- - 16.9
  - 14.49
  - 18.099999999999998
  - 14.709999999999999
- - 23.7
  - 14.49
  - 24.9
  - 14.709999999999999
- - 15.6
  - 25.29
  - 16.8
  - 25.51
- - 23.4
  - 25.29
  - 24.599999999999998
  - 25.51
- - 17.2
  - 27.889999999999997
  - 18.4
  - 28.11
- - 23.3
  - 27.889999999999997
  - 24.5
  - 28.11
- - 29.9
  - 11.890000000000002
  - 31.099999999999998
  - 12.110000000000001
- - 34.7
  - 11.890000000000002
  - 35.900000000000006
  - 12.110000000000001
- - 37.8
  - 11.890000000000002
  - 39.0
  - 12.110000000000001
- - 29.5
  - 14.49
  - 30.7
  - 14.709999999999999
- - 37.1
  - 14.49
  - 38.300000000000004
  - 14.709999999999999
- - 29.5
  - 25.29
  - 30.7
  - 25.51
- - 33.8
  - 25.29
  - 35.0
  - 25.51
- - 37.2
  - 25.29
  - 38.400000000000006
  - 25.51
- - 30.9
  - 27.889999999999997
  - 32.1
  - 28.11
- - 37.4
  - 27.889999999999997
  - 38.6
  - 28.11
- - 12.3
  - 0.0
  - 14.3
  - 0.2
furniture:
- name: bed_0
  kind: bed
  rect:
  - 1.4
  - 0.4
  - 3.2999999999999994
  - 1.3
  movable: true
- name: cabinet_1
  kind: cabinet
  rect:
  - 3.0
  - 11.2
  - 3.6
  - 11.8
  movable: false
- name: bed_2
  kind: bed
  rect:
  - 4.9
  - 0.4
  - 6.9
  - 1.3
  movable: true
- name: cabinet_3
  kind: cabinet
  rect:
  - 7.1
  - 11.2
  - 7.7
  - 11.8
  movable: false
- name: bed_4
  kind: bed
  rect:
  - 8.4
  - 0.4
  - 10.4
  - 1.3
  movable: true
- name: cabinet_5
  kind: cabinet
  rect:
  - 11.2
  - 11.2
  - 11.8
  - 11.8
  movable: false
- name: bed_6
  kind: bed
  rect:
  - 1.0
  - 18.8
  - 2.7
  - 19.7
  movable: true
- name: cabinet_7
  kind: cabinet
  rect:
  - 2.8
  - 14.8
  - 3.4
  - 15.4
  movable: false
- name: bed_8
  kind: bed
  rect:
  - 6.6
  - 18.8
  - 8.6
  - 19.7
  movable: true
- name: cabinet_9
  kind: cabinet
  rect:
  - 11.2
  - 14.8
  - 11.8
  - 15.4
  movable: false
- name: bed_10
  kind: bed
  rect:
  - 3.0
  - 20.3
  - 5.0
  - 21.2
  movable: true
- name: cabinet_11
  kind: cabinet
  rect:
  - 4.5
  - 24.6
  - 5.1
  - 25.2
  movable: false
- name: bed_12
  kind: bed
  rect:
  - 5.8
  - 20.3
  - 7.8
  - 21.2
  movable: true
- name: cabinet_13
  kind: cabinet
  rect:
  - 11.2
  - 24.6
  - 11.8
  - 25.2
  movable: false
- name: bed_14
  kind: bed
  rect:
  - 1.3
  - 38.7
  - 3.3
  - 39.6
  movable: true
- name: cabinet_15
  kind: cabinet
  rect:
  - 0.4
  - 28.2
  - 1.0
  - 28.8
  movable: false
- name: bed_16
  kind: bed
  rect:
  - 5.3
  - 38.7
  - 7.3
  - 39.6
  movable: true
- name: cabinet_17
  kind: cabinet
  rect:
  - 8.1
  - 28.2
  - 8.7
  - 28.8
  movable: false
- name: bed_18
  kind: bed
  rect:
  - 9.9
  - 38.7
  - 11.100000000000003
  - 39.6
  movable: true
- name: cabinet_19
  kind: cabinet
  rect:
  - 11.2
  - 28.2
  - 11.8
  - 28.8
  movable: false
- name: bed_20
  kind: bed
  rect:
  - 15.1
  - 0.4
  - 17.1
  - 1.3
  movable: true
- name: cabinet_21
  kind: cabinet
  rect:
  - 17.7
  - 11.2
  - 18.3
  - 11.8
  movable: false
- name: bed_22
  kind: bed
  rect:
  - 19.0
  - 0.4
  - 21.0
  - 1.3
  movable: true
- name: cabinet_23
  kind: cabinet
  rect:
  - 24.6
  - 11.2
  - 25.2
  - 11.8
  movable: false
- name: bed_24
  kind: bed
  rect:
  - 16.7
  - 18.8
  - 18.7
  - 19.7
  movable: true
- name: cabinet_25
  kind: cabinet
  rect:
  - 19.2
  - 14.8
  - 19.8
  - 15.4
  movable: false
- name: bed_26
  kind: bed
  rect:
  - 22.8
  - 18.8
  - 24.8
  - 19.7
  movable: true
- name: cabinet_27
  kind: cabinet
  rect:
  - 20.4
  - 14.8
  - 21.0
  - 15.4
  movable: false
- name: bed_28
  kind: bed
  rect:
  - 15.7
  - 20.3
  - 17.6
  - 21.2
  movable: true
- name: cabinet_29
  kind: cabinet
  rect:
  - 17.4
  - 24.6
  - 18.0
  - 25.2
  movable: false
- name: bed_30
  kind: bed
  rect:
  - 20.5
  - 20.3
  - 22.5
  - 21.2
  movable: true
- name: cabinet_31
  kind: cabinet
  rect:
  - 18.6
  - 24.6
  - 19.2
  - 25.2
  movable: false
- name: bed_32
  kind: bed
  rect:
  - 15.7
  - 38.7
  - 17.7
  - 39.6
  movable: true
- name: cabinet_33
  kind: cabinet
  rect:
  - 19.2
  - 28.2
  - 19.8
  - 28.8
  movable: false
- name: bed_34
  kind: bed
  rect:
  - 22.8
  - 38.7
  - 24.8
  - 39.6
  movable: true
- name: cabinet_35
  kind: cabinet
  rect:
  - 20.4
  - 28.2
  - 21.0
  - 28.8
  movable: false
- name: bed_36
  kind: bed
  rect:
  - 28.3
  - 0.4
  - 30.3
  - 1.3
  movable: true
- name: cabinet_37
  kind: cabinet
  rect:
  - 31.8
  - 11.2
  - 32.4
  - 11.8
  movable: false
- name: bed_38
  kind: bed
  rect:
  - 33.6
  - 0.4
  - 35.6
  - 1.3
  movable: true
- name: cabinet_39
  kind: cabinet
  rect:
  - 35.9
  - 11.2
  - 36.5
  - 11.8
  movable: false
- name: bed_40
  kind: bed
  rect:
  - 38.0
  - 0.4
  - 39.199999999999996
  - 1.3
  movable: true
- name: cabinet_41
  kind: cabinet
  rect:
  - 39.0
  - 11.2
  - 39.6
  - 11.8
  movable: false
- name: bed_42
  kind: bed
  rect:
  - 29.3
  - 18.8
  - 31.3
  - 19.7
  movable: true
- name: cabinet_43
  kind: cabinet
  rect:
  - 32.2
  - 14.8
  - 32.8
  - 15.4
  movable: false
- name: bed_44
  kind: bed
  rect:
  - 35.6
  - 18.8
  - 37.6
  - 19.7
  movable: true
- name: cabinet_45
  kind: cabinet
  rect:
  - 33.4
  - 14.8
  - 34.0
  - 15.4
  movable: false
- name: bed_46
  kind: bed
  rect:
  - 28.3
  - 20.3
  - 30.3
  - 21.2
  movable: true
- name: cabinet_47
  kind: cabinet
  rect:
  - 31.5
  - 24.6
  - 32.1
  - 25.2
  movable: false
- name: bed_48
  kind: bed
  rect:
  - 34.0
  - 20.3
  - 35.699999999999996
  - 21.2
  movable: true
- name: cabinet_49
  kind: cabinet
  rect:
  - 35.1
  - 24.6
  - 35.7
  - 25.2
  movable: false
- name: bed_50
  kind: bed
  rect:
  - 36.5
  - 20.3
  - 38.49999999999999
  - 21.2
  movable: true
- name: cabinet_51
  kind: cabinet
  rect:
  - 39.0
  - 24.6
  - 39.6
  - 25.2
  movable: false
- name: bed_52
  kind: bed
  rect:
  - 29.9
  - 38.7
  - 31.9
  - 39.6
  movable: true
- name: cabinet_53
  kind: cabinet
  rect:
  - 28.2
  - 28.2
  - 28.8
  - 28.8
  movable: false
- name: bed_54
  kind: bed
  rect:
  - 34.1
  - 38.7
  - 36.1
  - 39.6
  movable: true
- name: cabinet_55
  kind: cabinet
  rect:
  - 33.0
  - 28.2
  - 33.6
  - 28.8
  movable: false
- name: bench_56
  kind: bench
  rect:
  - 12.0
  - 14.0
  - 13.6
  - 14.45
  movable: false
- name: bench_57
  kind: bench
  rect:
  - 21.0
  - 14.0
  - 22.6
  - 14.45
  movable: false
- name: trolley_58
  kind: trolley
  rect:
  - 12.150000000000002
  - 5.0
  - 12.750000000000002
  - 6.0
  movable: true
- name: trolley_59
  kind: trolley
  rect:
  - 12.150000000000002
  - 19.0
  - 12.750000000000002
  - 20.0
  movable: true
- name: trolley_60
  kind: trolley
  rect:
  - 12.150000000000002
  - 33.0
  - 12.750000000000002
  - 34.0
  movable: true
- name: trolley_61
  kind: trolley
  rect:
  - 25.55
  - 5.0
  - 26.15
  - 6.0
  movable: true
- name: trolley_62
  kind: trolley
  rect:
  - 25.55
  - 19.0
  - 26.15
  - 20.0
  movable: true
- name: trolley_63
  kind: trolley
  rect:
  - 25.55
  - 33.0
  - 26.15
  - 34.0
  movable: true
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
