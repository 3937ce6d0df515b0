# Operations exempt from operation-4xx-response: health, readiness, metrics
# and this document take no parameters, no body and no key, so there is no
# client error for them to answer.
../../proto/openapi.yaml:
  operation-4xx-response:
    - '#/paths/~1healthz/get/responses'
    - '#/paths/~1readyz/get/responses'
    - '#/paths/~1metrics/get/responses'
    - '#/paths/~1v1~1openapi.yaml/get/responses'
