format_version: 1
values:
  - {value: 2, body: board_carrier, label: object}
  - {value: 3, body: board, label: object}
