using System.Globalization;
using System.Runtime.InteropServices;

namespace ClumsyCore.Tests.Scheduling;

/// <summary>
/// What Linux says about a thread of this process, read from <c>/proc/self/task/TID</c>: the system call it is blocked
/// in, its voluntary context switches, its scheduling policy and nice value. Lets a test tell a wait that sleeps in the
/// kernel from one that spins (the same outcome, a core's worth of CPU time), without any timing assertion.
/// </summary>
internal static class KernelView
{
    /// <summary>The futex system call number on this architecture.</summary>
    public static readonly long SysFutex = RuntimeInformation.ProcessArchitecture == Architecture.Arm64 ? 98 : 202;

    /// <summary>FUTEX_WAIT_BITSET | FUTEX_PRIVATE_FLAG.</summary>
    public const long FutexWaitBitsetPrivate = 9 | 128;

    /// <summary>FUTEX_WAKE | FUTEX_PRIVATE_FLAG.</summary>
    private const int FutexWakePrivate = 1 | 128;

    /// <summary>The calling thread's kernel thread id.</summary>
    public static int CurrentTid() => Gettid();

    /// <summary>
    /// The system call thread <paramref name="tid"/> is blocked in and its six arguments, or null while it runs (or is
    /// preempted) outside any system call. A vDSO clock read is not a system call.
    /// </summary>
    public static (long Number, ulong[] Args)? BlockedIn(int tid)
    {
        string line;
        try
        {
            line = File.ReadAllText($"/proc/self/task/{tid}/syscall").Trim();
        }
        catch (IOException)
        {
            return null; // the thread has ended
        }

        string[] parts = line.Split(' ');
        if (parts[0] == "running" || parts[0] == "-1" || parts.Length < 7)
        {
            return null;
        }

        ulong[] args = [.. parts.Skip(1).Take(6).Select(a => ulong.Parse(a.AsSpan(2), NumberStyles.HexNumber, CultureInfo.InvariantCulture))];
        return (long.Parse(parts[0], CultureInfo.InvariantCulture), args);
    }

    /// <summary>Whether thread <paramref name="tid"/> is blocked in a futex wait now (on any word when <paramref name="word"/> is null).</summary>
    public static bool InFutexWait(int tid, IntPtr? word = null) =>
        BlockedIn(tid) is { } call && call.Number == SysFutex && (word is null || call.Args[0] == (ulong)(long)word.Value);

    /// <summary>Waits up to 10 s for thread <paramref name="tid"/> to block in a futex wait (on <paramref name="word"/> if given).</summary>
    public static bool AwaitFutexWait(int tid, IntPtr? word = null) =>
        SpinWait.SpinUntil(() => InFutexWait(tid, word), TimeSpan.FromSeconds(10));

    /// <summary>Thread <paramref name="tid"/>'s voluntary context switches so far (each a block in the kernel).</summary>
    public static long VoluntarySwitches(int tid)
    {
        foreach (string line in File.ReadLines($"/proc/self/task/{tid}/status"))
        {
            if (line.StartsWith("voluntary_ctxt_switches:", StringComparison.Ordinal))
            {
                return long.Parse(line.AsSpan("voluntary_ctxt_switches:".Length).Trim(), CultureInfo.InvariantCulture);
            }
        }

        throw new InvalidOperationException("no voluntary_ctxt_switches line");
    }

    /// <summary>
    /// Samples thread <paramref name="tid"/> 20 times over about 100 ms: how many samples found it blocked in a futex
    /// wait, and how many times it blocked anew meanwhile (a wait that polls blocks over and over).
    /// </summary>
    public static (int Sleeping, long Blocks) Watch(int tid)
    {
        long switches = VoluntarySwitches(tid);
        int sleeping = 0;
        for (int i = 0; i < 20; i++)
        {
            Thread.Sleep(5);
            if (InFutexWait(tid))
            {
                sleeping++;
            }
        }

        return (sleeping, VoluntarySwitches(tid) - switches);
    }

    /// <summary>
    /// Asserts that thread <paramref name="tid"/>, in a wait with time left, sleeps in the kernel: it is found blocked
    /// in a futex wait first within 10 s, then in at least 15 of 20 samples, and blocks anew at most 5 times meanwhile
    /// (a spinning wait is found running; one that polls every millisecond blocks about 100 times).
    /// </summary>
    public static void AssertSleeps(int tid, string what)
    {
        Assert.True(AwaitFutexWait(tid), $"{what}: never seen asleep in a futex wait");
        (int sleeping, long blocks) = Watch(tid);
        Assert.True(sleeping >= 15, $"{what}: asleep in {sleeping} of 20 samples");
        Assert.True(blocks <= 5, $"{what}: blocked {blocks} times in about 100 ms");
    }

    /// <summary>The id of this process's thread whose name in /proc (its first 15 bytes) is <paramref name="comm"/>; 0 if none.</summary>
    public static int ThreadNamed(string comm)
    {
        foreach (string dir in Directory.EnumerateDirectories("/proc/self/task"))
        {
            try
            {
                if (File.ReadAllText(Path.Combine(dir, "comm")).TrimEnd('\n') == comm)
                {
                    return int.Parse(Path.GetFileName(dir), CultureInfo.InvariantCulture);
                }
            }
            catch (IOException)
            {
                // the thread ended meanwhile
            }
        }

        return 0;
    }

    /// <summary>How long thread <paramref name="tid"/> has run on a CPU so far, ns (0 once it has ended).</summary>
    public static long CpuNs(int tid)
    {
        try
        {
            return long.Parse(File.ReadAllText($"/proc/self/task/{tid}/schedstat").Split(' ')[0], CultureInfo.InvariantCulture);
        }
        catch (IOException)
        {
            return 0;
        }
    }

    /// <summary>Wakes at most <paramref name="count"/> threads sleeping on the futex word at <paramref name="word"/>; returns how many woke.</summary>
    public static long FutexWake(IntPtr word, int count) => Syscall(SysFutex, word, FutexWakePrivate, count, 0, 0, 0);

    /// <summary>The calling thread's scheduling policy (0 SCHED_OTHER, 1 SCHED_FIFO) and real-time priority.</summary>
    public static (int Policy, int Priority) Scheduling()
    {
        int policy = SchedGetScheduler(0);
        int priority = 0;
        Assert.Equal(0, SchedGetParam(0, ref priority));
        return (policy, priority);
    }

    /// <summary>The calling thread's nice value.</summary>
    public static int Nice()
    {
        Marshal.SetLastPInvokeError(0);
        int nice = GetPriority(0 /* PRIO_PROCESS: a tid names one thread */, Gettid());
        Assert.Equal(0, Marshal.GetLastPInvokeError()); // -1 is a nice value too: errno tells
        return nice;
    }

    /// <summary>Runs <paramref name="body"/> with the process's RLIMIT_NICE (soft and hard) at <paramref name="limit"/> if it may set it, then puts the old one back.</summary>
    /// <returns>Whether the limit could be set (raising the hard limit needs CAP_SYS_RESOURCE).</returns>
    public static bool WithNiceLimit(ulong limit, Action body)
    {
        const int RlimitNice = 13;
        var old = default(Rlimit);
        Assert.Equal(0, GetRlimit(RlimitNice, ref old));
        var raised = new Rlimit { Current = limit, Max = limit };
        if (SetRlimit(RlimitNice, ref raised) != 0)
        {
            return false;
        }

        try
        {
            body();
        }
        finally
        {
            Assert.Equal(0, SetRlimit(RlimitNice, ref old));
        }

        return true;
    }

    [StructLayout(LayoutKind.Sequential)]
    private struct Rlimit
    {
        public ulong Current;
        public ulong Max;
    }

    [DllImport("libc", EntryPoint = "gettid")]
    private static extern int Gettid();

    [DllImport("libc", EntryPoint = "syscall")]
    private static extern long Syscall(long number, nint a1, nint a2, nint a3, nint a4, nint a5, nint a6);

    [DllImport("libc", EntryPoint = "sched_getscheduler")]
    private static extern int SchedGetScheduler(int pid);

    [DllImport("libc", EntryPoint = "sched_getparam")]
    private static extern int SchedGetParam(int pid, ref int priority);

    [DllImport("libc", EntryPoint = "getpriority", SetLastError = true)]
    private static extern int GetPriority(int which, int who);

    [DllImport("libc", EntryPoint = "getrlimit")]
    private static extern int GetRlimit(int resource, ref Rlimit limit);

    [DllImport("libc", EntryPoint = "setrlimit")]
    private static extern int SetRlimit(int resource, ref Rlimit limit);
}

/// <summary>A wait run on a thread of its own, so that a test can watch it through <see cref="KernelView"/> and a wait that never ends fails the test rather than hanging it.</summary>
internal sealed class Waiter
{
    private readonly Thread _thread;
    private int _tid;
    private bool _result;
    private Exception? _error;

    public Waiter(Func<bool> wait)
    {
        _thread = new Thread(() =>
        {
            Volatile.Write(ref _tid, KernelView.CurrentTid());
            try
            {
                _result = wait();
            }
            catch (Exception ex)
            {
                _error = ex;
            }
        })
        { IsBackground = true, Name = "Waiter" };
        _thread.Start();
        Assert.True(SpinWait.SpinUntil(() => Volatile.Read(ref _tid) != 0, TimeSpan.FromSeconds(30)), "the waiting thread did not start");
    }

    /// <summary>The waiting thread's kernel thread id.</summary>
    public int Tid => Volatile.Read(ref _tid);

    /// <summary>Whether the wait has returned.</summary>
    public bool Ended => !_thread.IsAlive;

    /// <summary>Waits up to <paramref name="limit"/> (30 s by default) for the wait to return and gives what it returned.</summary>
    public bool Result(TimeSpan? limit = null)
    {
        Assert.True(_thread.Join(limit ?? TimeSpan.FromSeconds(30)), "the wait did not return");
        if (_error is not null)
        {
            throw new InvalidOperationException("the wait threw", _error);
        }

        return _result;
    }
}
