// The row form of the structured covariance propagation P <- F P F^T + Q: row by row of F_a P
// as sums of whole rows of P, and the leading block and the transposed cross block on Eigen
// packets (SIMD hosts). It computes the same products as the column form
// (covariance_kernel_columns.hpp) in another order and must equal propagate_covariance_dense()
// (propagation.hpp, which also picks the kernel for the target).
#pragma once

#include <type_traits>

#include "imunav/fusion/transition.hpp"

namespace imunav::fusion {

// The SIMD packet of the row form: the widest packet of T with at most MaxLanes lanes (8: the
// rows theta, p, v of X^T are handled as 8 rows plus one) and at most 32 bytes. 512-bit packets
// measured no faster on an AVX-512 host (AMD Zen 5), and GCC 12 warns falsely
// inside its 512-bit unpack intrinsics. kRowLanes<T> < 2: no packets (the column kernel is used).
// Packet types as template arguments: GCC warns that their alignment attribute is not part of
// the type, which does not matter here (they are only ever named, never stored by type).
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wignored-attributes"
#endif
namespace detail {
template <typename Packet, int MaxLanes>
struct RowPacketOf {
  using Half = typename Eigen::internal::unpacket_traits<Packet>::half;
  static constexpr bool kNarrow = Eigen::internal::unpacket_traits<Packet>::size <= MaxLanes && sizeof(Packet) <= 32;
  static constexpr bool kSmallest = std::is_same<Half, Packet>::value;
  using type = typename std::conditional_t<kNarrow || kSmallest, std::common_type<Packet>, RowPacketOf<Half, MaxLanes>>::type;
};
}  // namespace detail
template <typename T, int MaxLanes = 8>
using RowPacket = typename detail::RowPacketOf<typename Eigen::internal::packet_traits<T>::type, MaxLanes>::type;
template <typename T, int MaxLanes = 8>
constexpr int kRowLanes = Eigen::internal::unpacket_traits<RowPacket<T, MaxLanes>>::size;

// Row form of the same product, for SIMD hosts. Row r of X = F_a P is sum_k F(r,k) P(k,:), and
// P(k,:) is the contiguous column k of the symmetric P: every row of X is a few AXPYs over
// contiguous elements (most of the multiply-adds; the compiler vectorises them).
// What is left is mostly moving data, on Eigen packets of L = 2, 4 or 8 lanes (Pk):
//   rows 8..20 of columns 0..8 of P' are the rows of X (contiguous copies);
//   rows 0..7 of columns 9..20 are its columns, from L x L transposes of X (ptranspose);
//   the same transposed rows of X^T build P'_aa = F_a X^T by columns over the rows 0..7 (the
//   upper triangle is used: the lower one is its transpose, so P' is exactly symmetric);
//   row and column 8 (v_z) are scalars.
// The process noise of theta and v is added to the upper triangle before it is written. On an
// AVX-512 host (AMD Zen 5) this is faster than the previous form, whose transposed cross
// block was written by scalar stores (docs/performance.md).
// P may be the storage of a larger layout (S >= 21): only its leading 21 x 21 block is written
// (the padded reads of X's last packets read the next elements of a column, inside P).
template <typename T, int Lanes = kRowLanes<T>, int S>
void propagate_covariance_rows(Eigen::Matrix<T, S, S>& P, const Transition<T>& F, const ProcessNoise<T>& n, T fs) {
  using namespace State;
  using Eigen::internal::padd;
  using Eigen::internal::pblend;
  using Eigen::internal::pload;
  using Eigen::internal::pmadd;
  using Eigen::internal::pmul;
  using Eigen::internal::pset1;
  using Eigen::internal::pstore;
  using Eigen::internal::pstoreu;
  using Pk = RowPacket<T, Lanes>;
  constexpr int L = Eigen::internal::unpacket_traits<Pk>::size;
  static_assert(L == Lanes && 8 % L == 0 && L >= 2, "the row kernel needs packets of 2, 4 or 8 lanes");
  constexpr int N = kErrorDim;
  static_assert(S >= N, "the 21 error states lead the storage");
  constexpr int kTop = Velocity::err_idx + Velocity::err_dim;
  static_assert(Orientation::err_idx == 0 && Position::err_idx == 3 && Velocity::err_idx == 6 &&
                    DeltaAngleBias::err_idx == 9 && DeltaVelocityBias::err_idx == 12,
                "the structured propagation assumes theta, p, v, b_dtheta, b_dvel lead the error state");
  constexpr int th = 0, pp = 3, vv = 6, bth = 9, bv = 12;
  constexpr int kLead = bv + 3;            // the columns F_a has
  constexpr int kStride = (N + 7) / 8 * 8;  // rows of X padded to whole packets
  constexpr int kRows = 8;                  // rows of X^T handled as packets (theta, p, v_x, v_y)
  const T h = T(0.5) * F.dt;

  // X = F_a P by rows, over kStride columns: the last three read the next column of P (k < 15,
  // so inside P) and are never stored.
  alignas(64) T X[kTop][kStride];
  const T* row[kLead];  // row[k][j] = P(k, j) = P(j, k)
  for (int k = 0; k < kLead; ++k) row[k] = &P(0, k);
  for (int i = 0; i < 3; ++i) {
    const T a0 = F.A(i, 0), a1 = F.A(i, 1), a2 = F.A(i, 2);
    const T b0 = F.Th_bth(i, 0), b1 = F.Th_bth(i, 1), b2 = F.Th_bth(i, 2);
    T* x_th = X[th + i];
    for (int j = 0; j < kStride; ++j)
      x_th[j] = a0 * row[th][j] + a1 * row[th + 1][j] + a2 * row[th + 2][j] + b0 * row[bth][j] +
                b1 * row[bth + 1][j] + b2 * row[bth + 2][j];
    const T d = F.V_p(i), t0 = F.V_th(i, 0), t1 = F.V_th(i, 1), t2 = F.V_th(i, 2);
    const T e0 = F.V_bth(i, 0), e1 = F.V_bth(i, 1), e2 = F.V_bth(i, 2);
    const T g0 = F.V_bv(i, 0), g1 = F.V_bv(i, 1), g2 = F.V_bv(i, 2);
    const T* r_v = row[vv + i];
    const T* r_p = row[pp + i];
    T* x_v = X[vv + i];
    T* x_p = X[pp + i];
    for (int j = 0; j < kStride; ++j) {
      const T v = r_v[j] + d * r_p[j] + t0 * row[th][j] + t1 * row[th + 1][j] + t2 * row[th + 2][j] +
                  e0 * row[bth][j] + e1 * row[bth + 1][j] + e2 * row[bth + 2][j] + g0 * row[bv][j] +
                  g1 * row[bv + 1][j] + g2 * row[bv + 2][j];
      x_v[j] = v;
      x_p[j] = r_p[j] + h * (r_v[j] + v);
    }
  }

  // P'_aa by columns (YC[s][r] = P'(r, s), rows 0..7 as packets) from X^T = P F_a^T:
  // column s of P'_aa is sum_k F_a(s, k) X^T(k, :), and row k of X^T comes from the L x L
  // transposes of rows 0..7 of X, one row block at a time; each transposed row k >= 9 is also
  // rows 0..7 of column k of P' (the cross block above the diagonal). Column k of F_a is sparse:
  //   theta_c: A(:,c) on theta rows, V_th(:,c) on v rows (and h V_th(:,c) on p rows, via v)
  //   p_i:     1 on p_i (and h V_p(i)), V_p(i) on v_i
  //   v_i:     1 on v_i, dt = h + h on p_i (h directly, h via v_i)
  //   b_dtheta_c: Th_bth(:,c) on theta, V_bth(:,c) on v;   b_dvel_c: V_bv(:,c) on v
  // so the p rows are p_i = (X^T(p_i) + h X^T(v_i)) + h v_i. The process noise of theta and v
  // is added to the upper triangle as multiples of unit packets.
  constexpr int NB = kRows / L;  // row blocks
  alignas(64) static constexpr T kUnit[kRows][kRows] = {{1, 0, 0, 0, 0, 0, 0, 0}, {0, 1, 0, 0, 0, 0, 0, 0},
                                                      {0, 0, 1, 0, 0, 0, 0, 0}, {0, 0, 0, 1, 0, 0, 0, 0},
                                                      {0, 0, 0, 0, 1, 0, 0, 0}, {0, 0, 0, 0, 0, 1, 0, 0},
                                                      {0, 0, 0, 0, 0, 0, 1, 0}, {0, 0, 0, 0, 0, 0, 0, 1}};
  const NavigationNoise<T> q = navigation_noise(F, n, fs);
  const Pk hh = pset1<Pk>(h);
  alignas(64) T YC[kTop][kRows];
  for (int b = 0; b < NB; ++b) {
    const int r0 = b * L;
    Pk y_th[3], y_v[3], y_p[3];
    IMUNAV_UNROLL for (int k0 = 0; k0 < kStride; k0 += L) {
      Eigen::internal::PacketBlock<Pk, L> blk;
      for (int m = 0; m < L; ++m) blk.packet[m] = pload<Pk>(&X[r0 + m][k0]);
      Eigen::internal::ptranspose(blk);
      IMUNAV_UNROLL for (int m = 0; m < L; ++m) {
        const int k = k0 + m;
        const Pk x = blk.packet[m];  // X^T(k, r0 .. r0 + L - 1)
        if (k >= kTop && k < N) pstoreu(&P(r0, k), x);
        if (k < th + 3) {
          const int c = k - th;
          IMUNAV_UNROLL for (int i = 0; i < 3; ++i) {
            y_th[i] = c == 0 ? pmul(pset1<Pk>(F.A(i, c)), x) : pmadd(pset1<Pk>(F.A(i, c)), x, y_th[i]);
            y_v[i] = c == 0 ? pmul(pset1<Pk>(F.V_th(i, c)), x) : pmadd(pset1<Pk>(F.V_th(i, c)), x, y_v[i]);
          }
        } else if (k < pp + 3) {
          const int i = k - pp;
          y_v[i] = pmadd(pset1<Pk>(F.V_p(i)), x, y_v[i]);
          y_p[i] = x;
        } else if (k < vv + 3) {
          const int i = k - vv;
          y_v[i] = padd(x, y_v[i]);
          y_p[i] = pmadd(hh, x, y_p[i]);
        } else if (k < bth + 3) {
          const int c = k - bth;
          IMUNAV_UNROLL for (int i = 0; i < 3; ++i) {
            y_th[i] = pmadd(pset1<Pk>(F.Th_bth(i, c)), x, y_th[i]);
            y_v[i] = pmadd(pset1<Pk>(F.V_bth(i, c)), x, y_v[i]);
          }
        } else if (k < bv + 3) {
          const int c = k - bv;
          IMUNAV_UNROLL for (int i = 0; i < 3; ++i) y_v[i] = pmadd(pset1<Pk>(F.V_bv(i, c)), x, y_v[i]);
        }
      }
    }
    IMUNAV_UNROLL for (int i = 0; i < 3; ++i) {
      y_p[i] = pmadd(hh, y_v[i], y_p[i]);
      if ((th + i) / L == b) y_th[i] = pmadd(pset1<Pk>(q.theta(i)), pload<Pk>(&kUnit[th + i][r0]), y_th[i]);
      IMUNAV_UNROLL for (int j = 0; j <= i; ++j) {
        if (vv + j < kRows && (vv + j) / L == b)
          y_v[i] = pmadd(pset1<Pk>(q.v(j, i)), pload<Pk>(&kUnit[vv + j][r0]), y_v[i]);
      }
      pstore(&YC[th + i][r0], y_th[i]);
      pstore(&YC[pp + i][r0], y_p[i]);
      pstore(&YC[vv + i][r0], y_v[i]);
    }
  }
  // P'(8, 8) with its noise: row 8 of X^T is row 8 of X.
  constexpr int kLast = kTop - 1;
  const T p88 = transition_row_v(F, 2, X[kLast]) + q.v(2, 2);

  // Rows 8..20 of columns 0..8 from the rows of X, loaded at the alignment they were stored
  // with (a load that straddles two earlier stores cannot be forwarded from them); row 8 is
  // overwritten by the leading block below.
  for (int c = 0; c < kTop; ++c) {
    T* col = &P(0, c);
    for (int j0 = kRows; j0 + L <= N; j0 += L) pstoreu(col + j0, pload<Pk>(&X[c][j0]));
    for (int j = (N - kRows) / L * L + kRows; j < N; ++j) col[j] = X[c][j];
  }
  // The leading 8 x 8 block: the upper triangle of YC and below it its transpose YT (blocks at
  // or below the diagonal only).
  alignas(64) T YT[kRows][kRows];  // YT[c][r] = YC[r][c]
  for (int c0 = 0; c0 < kRows; c0 += L)
    for (int r0 = c0; r0 < kRows; r0 += L) {
      Eigen::internal::PacketBlock<Pk, L> blk;
      for (int i = 0; i < L; ++i) blk.packet[i] = pload<Pk>(&YC[r0 + i][c0]);
      Eigen::internal::ptranspose(blk);
      for (int i = 0; i < L; ++i) pstore(&YT[c0 + i][r0], blk.packet[i]);
    }
  for (int c = 0; c < kRows; ++c) {
    T* col = &P(0, c);
    for (int r0 = 0; r0 < kRows; r0 += L) {
      if (r0 + L - 1 <= c) {
        pstoreu(col + r0, pload<Pk>(&YC[c][r0]));
      } else if (r0 > c) {
        pstoreu(col + r0, pload<Pk>(&YT[c][r0]));
      } else {
        Eigen::internal::Selector<L> upper;
        for (int m = 0; m < L; ++m) upper.select[m] = r0 + m <= c;
        pstoreu(col + r0, pblend(upper, pload<Pk>(&YC[c][r0]), pload<Pk>(&YT[c][r0])));
      }
    }
    col[kLast] = YC[kLast][c];
  }
  T* col8 = &P(0, kLast);
  for (int r0 = 0; r0 < kRows; r0 += L) pstoreu(col8 + r0, pload<Pk>(&YC[kLast][r0]));
  col8[kLast] = p88;
  for (int j = kTop; j < N; ++j) P(kLast, j) = X[kLast][j];
  add_bias_process_noise(P, F, n, fs);
}
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

}  // namespace imunav::fusion
