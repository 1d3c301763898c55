namespace ClumsyCore;

/// <summary>
/// A shared worker's agenda: the works it runs, filed by deadline, and when to wake next. One
/// bucket per window of deadlines (one deadline without a tolerance, half the tolerance with one),
/// holding the works due then in (deadline, <see cref="DriveWork.SortKey"/>) order, and a heap of
/// the buckets' windows.
/// </summary>
/// <remarks>
/// <para>Works that share a window (a simulation's tasks started at one instant, a real-time fleet's
/// ticks within a wake-up) cost one heap operation per window, not one per work; a bucket whose works
/// come back in phase is filed again as it is; nothing here takes a lock.</para>
/// <para>The tolerance: a bucket runs once its latest deadline has come, and the worker wakes at the
/// earliest bucket's first deadline + the tolerance (a window is half the tolerance, so by then the
/// whole window has come): the works due in between run in one wake-up, each at most the tolerance
/// late, never early, still on its own deadline.</para>
/// <para>Not thread-safe: the worker's thread alone uses it.</para>
/// </remarks>
internal sealed class WorkAgenda
{
    /// <summary>The buckets by window (see <see cref="WindowOf"/>).</summary>
    private readonly Dictionary<long, Bucket> _buckets = [];

    /// <summary>The buckets' windows, earliest first.</summary>
    private readonly PriorityQueue<Bucket, long> _deadlines = new();

    /// <summary>Emptied buckets for reuse.</summary>
    private readonly Stack<Bucket> _spareBuckets = new();

    /// <summary>Reads the clock.</summary>
    private readonly Func<long> _now;

    /// <summary>How late, in nanoseconds, a work may run so that several deadlines share a wake-up.</summary>
    private readonly long _toleranceNs;

    /// <summary>
    /// How wide a bucket's window of deadlines is: 1 ns without a tolerance (a bucket per
    /// deadline, as a simulation's tasks started at one instant share them); half the tolerance
    /// with one, so that the ticks of a real-time fleet, whose deadlines all differ, share a few
    /// buckets per wake-up instead of costing a heap and a dictionary operation each.
    /// </summary>
    private readonly long _windowNs;

    /// <summary>The bucket last added to (most work due next goes to the same one).</summary>
    private Bucket? _lastBucket;

    /// <summary>Creates an empty agenda.</summary>
    /// <param name="now">Reads the clock the deadlines are on.</param>
    /// <param name="toleranceNs">How late a work may run to share a wake-up, in nanoseconds; 0 or more.</param>
    public WorkAgenda(Func<long> now, long toleranceNs)
    {
        ArgumentNullException.ThrowIfNull(now);
        ArgumentOutOfRangeException.ThrowIfNegative(toleranceNs);
        _now = now;
        _toleranceNs = toleranceNs;
        _windowNs = Math.Max(1, toleranceNs / 2);
    }

    /// <summary>Whether works may run late to share a wake-up.</summary>
    public bool HasTolerance => _toleranceNs > 0;

    /// <summary>Files <paramref name="w"/>, due at <paramref name="deadline"/>, at a new version (older entries of it go stale).</summary>
    /// <param name="w">The work.</param>
    /// <param name="deadline">When it is due.</param>
    public void Schedule(DriveWork w, long deadline)
    {
        w.Version++;
        File(w, deadline);
    }

    /// <summary>Files <paramref name="w"/> by what its <see cref="DriveWork.Run"/> or <see cref="DriveWork.Replan"/> returned.</summary>
    /// <param name="w">The work.</param>
    /// <param name="result">A deadline, <see cref="DriveWork.Idle"/> (its entries go stale) or <see cref="DriveWork.Finished"/>.</param>
    public void Reschedule(DriveWork w, long result)
    {
        if (result == DriveWork.Finished)
        {
            w.IsFinished = true;
            return;
        }

        w.Version++;
        if (result != DriveWork.Idle)
        {
            File(w, result);
        }
    }

    /// <summary>
    /// Runs every bucket whose deadlines have all come, each in (deadline, sort key) order, and files
    /// each work again by what it returned.
    /// </summary>
    public void RunDue()
    {
        long now = _now();
        while (_deadlines.TryPeek(out Bucket? bucket, out long window) && bucket.MaxDeadline <= now)
        {
            _deadlines.Dequeue();
            _buckets.Remove(window);
            if (ReferenceEquals(_lastBucket, bucket))
            {
                _lastBucket = null;
            }

            if (bucket.SortIfNeeded())
            {
                now = _now();
            }

            // The works whose next deadline falls in the same window as the first one's (ticks in
            // phase: the common case) stay in this bucket, and the bucket is filed again under that
            // window: no entry moves, only its version and deadline are updated in place.
            Entry[] items = bucket.Items;
            int count = bucket.Count;
            bool ran = false;
            int kept = 0;
            long keptWindow = 0, min = 0, max = 0, lastDeadline = 0, lastKey = 0;
            bool unsorted = false;
            for (int i = 0; i < count; i++)
            {
                ref Entry e = ref items[i];
                DriveWork w = e.Work;
                if (w.IsFinished || w.Version != e.Version)
                {
                    continue;
                }

                ran = true;
                long result = w.Run(ref now);
                if (result == DriveWork.Finished)
                {
                    w.IsFinished = true;
                    continue;
                }

                long version = ++w.Version;
                if (result == DriveWork.Idle)
                {
                    continue;
                }

                long resultWindow = WindowOf(result);
                if (kept == 0)
                {
                    keptWindow = resultWindow;
                    min = max = result;
                }
                else if (resultWindow != keptWindow)
                {
                    File(w, result);
                    continue;
                }
                else
                {
                    min = Math.Min(min, result);
                    max = Math.Max(max, result);
                    unsorted |= result < lastDeadline || (result == lastDeadline && e.SortKey < lastKey);
                }

                (lastDeadline, lastKey) = (result, e.SortKey);
                if (kept == i)
                {
                    e.Version = version;
                    e.Deadline = result;
                }
                else
                {
                    items[kept] = new Entry(w, version, e.SortKey, result);
                }

                kept++;
            }

            if (kept > 0)
            {
                bucket.Truncate(kept, min, max, unsorted);
                Refile(bucket, keptWindow);
            }
            else
            {
                bucket.Clear();
                _spareBuckets.Push(bucket);
            }

            if (!ran)
            {
                // Only stale entries: nothing read the clock since the last reading.
                now = _now();
            }
        }
    }

    /// <summary>
    /// When to wake next, or <see cref="long.MaxValue"/> for nothing planned: at the earliest
    /// bucket's last deadline without a tolerance (each bucket holds one deadline then); with one,
    /// at its first deadline + the tolerance, by when every deadline of the bucket has come.
    /// </summary>
    /// <returns>A timestamp, or <see cref="long.MaxValue"/>.</returns>
    public long NextWake()
    {
        if (!_deadlines.TryPeek(out Bucket? b, out _))
        {
            return long.MaxValue;
        }

        // Saturated below long.MaxValue, which means "nothing planned": a deadline up to the tolerance
        // before the end of time still wakes the worker (at the last timestamp), and the sum cannot overflow.
        long patient = b.MinDeadline >= long.MaxValue - _toleranceNs ? long.MaxValue - 1 : b.MinDeadline + _toleranceNs;
        return Math.Max(patient, b.MaxDeadline);
    }

    /// <summary>
    /// Files a bucket that was just run under its entries' next window, or appends them to the
    /// bucket already filed there.
    /// </summary>
    private void Refile(Bucket bucket, long window)
    {
        if (_buckets.TryGetValue(window, out Bucket? existing))
        {
            Entry[] items = bucket.Items;
            for (int i = 0; i < bucket.Count; i++)
            {
                existing.Add(items[i]);
            }

            bucket.Clear();
            _spareBuckets.Push(bucket);
            return;
        }

        bucket.Window = window;
        _buckets.Add(window, bucket);
        _deadlines.Enqueue(bucket, window);
    }

    /// <summary>The window a deadline falls in (windows are <see cref="_windowNs"/> wide and never overlap).</summary>
    private long WindowOf(long deadline)
    {
        long w = deadline / _windowNs;
        return deadline < 0 && w * _windowNs != deadline ? w - 1 : w;
    }

    /// <summary>Puts <paramref name="w"/> (at its current version) in the bucket of <paramref name="deadline"/>'s window.</summary>
    private void File(DriveWork w, long deadline)
    {
        long window = WindowOf(deadline);
        Bucket? b = _lastBucket;
        if (b is null || b.Window != window)
        {
            if (!_buckets.TryGetValue(window, out b))
            {
                b = _spareBuckets.Count > 0 ? _spareBuckets.Pop() : new Bucket();
                b.Window = window;
                _buckets.Add(window, b);
                _deadlines.Enqueue(b, window);
            }

            _lastBucket = b;
        }

        b.Add(new Entry(w, w.Version, w.SortKey, deadline));
    }

    /// <summary>An agenda entry: the work, the version it was filed at (older ones are stale) and its deadline.</summary>
    private struct Entry(DriveWork work, long version, long sortKey, long deadline)
    {
        /// <summary>The work.</summary>
        public readonly DriveWork Work = work;

        /// <summary>The work's version when it was filed; a different one now makes the entry stale.</summary>
        public long Version = version;

        /// <summary>The work's order within one instant.</summary>
        public readonly long SortKey = sortKey;

        /// <summary>When the work is due.</summary>
        public long Deadline = deadline;
    }

    /// <summary>The work due in one window of deadlines (one deadline without a tolerance).</summary>
    private sealed class Bucket
    {
        /// <summary>Orders entries by deadline, then sort key: movement before conditions, lower task ids first.</summary>
        private static readonly Comparer<Entry> s_byTask = Comparer<Entry>.Create(static (a, b) => a.Deadline != b.Deadline ? a.Deadline.CompareTo(b.Deadline) : a.SortKey.CompareTo(b.SortKey));

        /// <summary>Whether <see cref="Items"/> is out of (deadline, sort key) order.</summary>
        private bool _unsorted;

        /// <summary>The window (see <see cref="WindowOf"/>).</summary>
        public long Window { get; set; }

        /// <summary>The earliest deadline of the entries (meaningful when there are some).</summary>
        public long MinDeadline { get; private set; }

        /// <summary>The latest deadline of the entries: the bucket runs once it has come.</summary>
        public long MaxDeadline { get; private set; }

        /// <summary>The entries (the first <see cref="Count"/>).</summary>
        public Entry[] Items { get; private set; } = new Entry[4];

        /// <summary>How many entries.</summary>
        public int Count { get; private set; }

        public void Add(Entry e)
        {
            if (Count == Items.Length)
            {
                Entry[] bigger = new Entry[Items.Length * 2];
                Array.Copy(Items, bigger, Count);
                Items = bigger;
            }

            if (Count == 0)
            {
                MinDeadline = MaxDeadline = e.Deadline;
            }
            else
            {
                ref Entry last = ref Items[Count - 1];
                _unsorted |= e.Deadline < last.Deadline || (e.Deadline == last.Deadline && e.SortKey < last.SortKey);
                MinDeadline = Math.Min(MinDeadline, e.Deadline);
                MaxDeadline = Math.Max(MaxDeadline, e.Deadline);
            }

            Items[Count++] = e;
        }

        /// <summary>Sorts the entries if they were added out of order; true if it sorted (time passed).</summary>
        public bool SortIfNeeded()
        {
            if (!_unsorted)
            {
                return false;
            }

            Array.Sort(Items, 0, Count, s_byTask);
            _unsorted = false;
            return true;
        }

        /// <summary>Keeps the first <paramref name="count"/> entries, whose deadlines span <paramref name="min"/> to <paramref name="max"/>.</summary>
        public void Truncate(int count, long min, long max, bool unsorted)
        {
            Array.Clear(Items, count, Count - count);
            Count = count;
            MinDeadline = min;
            MaxDeadline = max;
            _unsorted = unsorted;
        }

        public void Clear()
        {
            Array.Clear(Items, 0, Count);
            Count = 0;
            _unsorted = false;
        }
    }
}
