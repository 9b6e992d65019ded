// Fixed-capacity containers of the online engine: no heap, capacities are template constants.
//   Ring<V, N>            first-in first-out, oldest at front(); push refuses when full
//   TimeQueue<V, N>       kept sorted by V::t_us (out-of-order arrivals are inserted in place);
//                         when full, the oldest entry is given up to make room
#pragma once

#include <cstdint>

namespace imunav::online {

template <class V, int N>
class Ring {
  static_assert(N > 0, "capacity");

 public:
  int size() const { return n_; }
  bool empty() const { return n_ == 0; }
  bool full() const { return n_ == N; }
  static constexpr int capacity() { return N; }
  // i = 0 is the oldest entry.
  const V& operator[](int i) const { return v_[(head_ + i) % N]; }
  const V& front() const { return v_[head_]; }
  const V& back() const { return v_[(head_ + n_ - 1) % N]; }
  bool push(const V& v) {
    if (n_ == N) return false;
    v_[(head_ + n_) % N] = v;
    ++n_;
    return true;
  }
  void pop() {
    if (n_ == 0) return;
    head_ = (head_ + 1) % N;
    --n_;
  }
  void clear() { head_ = n_ = 0; }

 private:
  V v_[N] = {};
  int head_ = 0, n_ = 0;
};

template <class V, int N>
class TimeQueue {
  static_assert(N > 0, "capacity");

 public:
  int size() const { return n_; }
  bool empty() const { return n_ == 0; }
  const V& front() const { return v_[0]; }
  // Inserts in time order (after entries with the same time). Returns false when an entry had
  // to be given up for it (the queue was full): the oldest one.
  bool insert(const V& v) {
    bool kept_all = true;
    if (n_ == N) {
      pop();
      kept_all = false;
    }
    int i = n_;
    while (i > 0 && v_[i - 1].t_us > v.t_us) {
      v_[i] = v_[i - 1];
      --i;
    }
    v_[i] = v;
    ++n_;
    return kept_all;
  }
  void pop() {
    if (n_ == 0) return;
    for (int i = 1; i < n_; ++i) v_[i - 1] = v_[i];
    --n_;
  }
  void clear() { n_ = 0; }

 private:
  V v_[N] = {};
  int n_ = 0;
};

}  // namespace imunav::online
