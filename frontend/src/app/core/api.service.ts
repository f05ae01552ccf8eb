import { HttpClient, HttpErrorResponse } from '@angular/common/http';
import { Injectable, inject } from '@angular/core';
import { Observable, catchError, from, switchMap, throwError } from 'rxjs';

import { toApiError } from './api-error';
import { CameraJson, GarmentInfo, GarmentVersion } from './api.models';

const API = '/api';

/** Every HTTP call of the app. Failures arrive as `ApiError`s with a message in plain words. */
@Injectable({ providedIn: 'root' })
export class ApiService {
  private readonly http = inject(HttpClient);

  /** Generates a garment from a sketch (a PNG data URL); `fit`: then fits it to the sketch's
   * lines (closer to the drawing, a few seconds more). */
  createGarment(sketch: string, fit = false): Observable<GarmentVersion> {
    const body = fit ? { sketch, fit } : { sketch };
    return this.call(this.http.post<GarmentVersion>(`${API}/garments`, body));
  }

  /** Edits a garment so that its contour seen from `camera` follows `sketch`; `hold`: views
   * whose contour should stay as they are (a side edit holds the front the person drew). */
  editGarment(
    id: string,
    sketch: string,
    camera: CameraJson,
    hold?: readonly CameraJson[],
  ): Observable<GarmentVersion> {
    const body = hold?.length ? { sketch, camera, hold } : { sketch, camera };
    return this.call(
      this.http.post<GarmentVersion>(`${API}/garments/${encodeURIComponent(id)}/edit`, body),
    );
  }

  /** The contour sketch (PNG) of the garment's current mesh seen from `camera`. */
  capture(id: string, camera: CameraJson): Observable<Blob> {
    const url = `${API}/garments/${encodeURIComponent(id)}/capture`;
    return this.call(this.http.post(url, { camera }, { responseType: 'blob' }));
  }

  /** Makes a version current again (the next edit starts from it): the one generated from
   * the first sketch, or `version`. Every version stays. */
  reset(id: string, version = 1): Observable<GarmentVersion> {
    const url = `${API}/garments/${encodeURIComponent(id)}/reset`;
    return this.call(this.http.post<GarmentVersion>(url, { version }));
  }

  /** A garment and the list of its versions. */
  garment(id: string): Observable<GarmentInfo> {
    return this.call(this.http.get<GarmentInfo>(`${API}/garments/${encodeURIComponent(id)}`));
  }

  /** Names a garment (null: removes its name); the server tidies the name's spaces. */
  renameGarment(id: string, name: string | null): Observable<GarmentInfo> {
    const url = `${API}/garments/${encodeURIComponent(id)}`;
    return this.call(this.http.patch<GarmentInfo>(url, { name }));
  }

  /** Removes a garment and all its versions from the server. */
  deleteGarment(id: string): Observable<void> {
    const url = `${API}/garments/${encodeURIComponent(id)}`;
    return this.call(this.http.delete<void>(url));
  }

  /** A file by its URL: a mesh (one of the URLs in `GarmentVersion.files`) or an example
   * sketch. */
  meshFile(url: string): Observable<Blob> {
    return this.call(this.http.get(url, { responseType: 'blob' }));
  }

  private call<T>(request: Observable<T>): Observable<T> {
    return request.pipe(
      catchError((error: unknown) =>
        error instanceof HttpErrorResponse
          ? from(toApiError(error)).pipe(switchMap((apiError) => throwError(() => apiError)))
          : throwError(() => error),
      ),
    );
  }
}
