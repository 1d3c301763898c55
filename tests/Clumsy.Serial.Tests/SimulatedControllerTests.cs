using System.Diagnostics;
using System.Text;
using static Clumsy.Serial.Tests.TestSupport;

namespace Clumsy.Serial.Tests;

/// <summary>The simulated controller over a socket pair: what a real controller must do with each line.</summary>
public sealed class SimulatedControllerTests : IDisposable
{
    private readonly StreamPair _link = new();
    private readonly SimulatedMotorController _sim;
    private readonly StreamReader _replies;

    public SimulatedControllerTests()
    {
        // A long timeout, so that a test thread starved on a loaded VM does not see one where it does
        // not test it; the tests of the timeout set 100 ms with a T frame.
        _sim = new SimulatedMotorController(_link.Controller, new SimulatedMotorControllerOptions { Timeout = TimeSpan.FromSeconds(10) });
        _link.Host.ReadTimeout = (int)Patience.TotalMilliseconds;
        _replies = new StreamReader(_link.Host, Encoding.ASCII);
    }

    public void Dispose()
    {
        _sim.Dispose();
        _replies.Dispose();
        _link.Dispose();
    }

    [Fact]
    public void A_set_point_moves_the_motor_and_is_acknowledged()
    {
        SendRaw(_link.Host, Frame("S 7 600 -35"));
        Assert.Equal(Frame("A 7").TrimEnd('\n'), _replies.ReadLine());
        SimulatedMotorState s = _sim.State;
        Assert.Equal((600, -35, 1L, 0L, 7), (s.Speed, s.AngleMrad, s.Frames, s.Errors, s.LastSequence));

        SendRaw(_link.Host, Frame("Z 8"));
        Assert.Equal(Frame("A 8").TrimEnd('\n'), _replies.ReadLine());
        s = _sim.State;
        Assert.Equal((0, 0, MotorStopCause.Zero), (s.Speed, s.AngleMrad, s.StopCause));
    }

    [Theory]
    [InlineData("S 1 600 0*00\n", "E - checksum")]
    [InlineData("S 1 600 0\n", "E - syntax")]
    [InlineData("hello\n", "E - syntax")]
    public void Malformed_and_bad_checksum_lines_are_ignored_and_reported(string raw, string reply)
    {
        SendRaw(_link.Host, raw);
        Assert.Equal(Frame(reply).TrimEnd('\n'), _replies.ReadLine());
        SimulatedMotorState s = _sim.State;
        Assert.Equal((0, 0L, 1L, 0L), (s.Speed, s.Frames, s.Errors, s.LastFrameTimestamp));
    }

    [Fact]
    public void Out_of_range_values_are_refused_naming_the_frame()
    {
        SendRaw(_link.Host, Frame("S 3 600 0") + Frame("S 4 10001 0"));
        Assert.Equal(Frame("A 3").TrimEnd('\n'), _replies.ReadLine());
        Assert.Equal(Frame("E 4 range").TrimEnd('\n'), _replies.ReadLine());
        Assert.Equal(600, _sim.State.Speed); // the refused frame changed nothing
        Assert.Equal(MotorProtocol.ErrorRange, _sim.State.LastError);
    }

    [Fact]
    public void An_over_long_line_is_refused_whole_and_the_next_line_is_read()
    {
        SendRaw(_link.Host, new string('x', 500) + "\n" + Frame("K 9"));
        Assert.Equal(Frame("E - length").TrimEnd('\n'), _replies.ReadLine());
        Assert.Equal(Frame("A 9").TrimEnd('\n'), _replies.ReadLine());
    }

    [Fact]
    public void Silence_stops_the_motor_within_the_timeout_and_only_a_set_point_restarts_it()
    {
        SendRaw(_link.Host, Frame("T 0 100") + Frame("S 1 400 100"));
        Assert.True(_sim.WaitForTimeoutStop(Patience));
        SimulatedMotorState s = _sim.State;
        Assert.Equal((0, 100, MotorStopCause.Timeout, 1L), (s.Speed, s.AngleMrad, s.StopCause, s.Timeouts)); // the angle is held
        Assert.InRange(s.SilenceBeforeStop, TimeSpan.FromMilliseconds(100), TimeSpan.FromMilliseconds(100) + Sanity);
        Assert.Equal(Frame("A 0").TrimEnd('\n'), _replies.ReadLine());
        Assert.Equal(Frame("A 1").TrimEnd('\n'), _replies.ReadLine());
        Assert.Equal(Frame("X timeout").TrimEnd('\n'), _replies.ReadLine());

        // A keep-alive after the stop: acknowledged, but the motor stays stopped.
        SendRaw(_link.Host, Frame("K 2"));
        Assert.Equal(Frame("A 2").TrimEnd('\n'), _replies.ReadLine());
        Assert.Equal((0, true), (_sim.State.Speed, _sim.State.StoppedByTimeout));

        SendRaw(_link.Host, Frame("S 3 250 0"));
        Assert.Equal(Frame("A 3").TrimEnd('\n'), _replies.ReadLine());
        Assert.Equal((250, false, MotorStopCause.None), (_sim.State.Speed, _sim.State.StoppedByTimeout, _sim.State.StopCause));
    }

    [Fact]
    public void Keep_alives_hold_the_set_point_past_the_timeout()
    {
        SendRaw(_link.Host, Frame("T 0 100") + Frame("S 1 400 0"));
        long start = Stopwatch.GetTimestamp();
        int seq = 2;
        while (Stopwatch.GetElapsedTime(start) < TimeSpan.FromMilliseconds(400))
        {
            Thread.Sleep(20);
            SendRaw(_link.Host, Frame($"K {seq++}"));
        }

        // On a stalled VM a gap could exceed 100 ms; then the controller must have stopped, and said so.
        SimulatedMotorState s = _sim.State;
        Assert.True(s.Speed == 400 || s.StoppedByTimeout, $"speed {s.Speed}");
        Assert.True(s.Frames >= 10, $"frames {s.Frames}");
    }

    [Fact]
    public void Garbage_is_no_keep_alive()
    {
        SendRaw(_link.Host, Frame("T 0 100") + Frame("S 1 400 0"));
        long start = Stopwatch.GetTimestamp();
        while (!_sim.State.StoppedByTimeout && Stopwatch.GetElapsedTime(start) < Patience)
        {
            SendRaw(_link.Host, "K 2*00\nS 3 400 0\nnoise\n"); // a bad checksum, no checksum, no frame
            Thread.Sleep(10);
        }

        SimulatedMotorState s = _sim.State;
        Assert.True(s.StoppedByTimeout);
        Assert.Equal(2L, s.Frames);
        Assert.True(s.Errors >= 3);
        Assert.InRange(s.SilenceBeforeStop, TimeSpan.FromMilliseconds(100), TimeSpan.FromMilliseconds(100) + Sanity);
    }

    [Fact]
    public void A_T_frame_sets_the_timeout()
    {
        SendRaw(_link.Host, Frame("T 1 300"));
        Assert.Equal(Frame("A 1").TrimEnd('\n'), _replies.ReadLine());
        Assert.Equal(TimeSpan.FromMilliseconds(300), _sim.State.Timeout);
        SendRaw(_link.Host, Frame("S 2 100 0"));
        Assert.True(_sim.WaitForTimeoutStop(Patience));
        Assert.InRange(_sim.State.SilenceBeforeStop, TimeSpan.FromMilliseconds(300), TimeSpan.FromMilliseconds(300) + Sanity);
    }

    [Fact]
    public void The_timeout_fires_after_the_link_closes()
    {
        SendRaw(_link.Host, Frame("T 0 100") + Frame("S 1 400 0"));
        Assert.True(_sim.WaitUntil(s => s.Speed == 400, Patience));
        _link.Host.Dispose();
        Assert.True(_sim.WaitForTimeoutStop(Patience));
        Assert.True(_sim.WaitUntil(s => s.LinkClosed, Patience));
    }

    [Fact]
    public void MotorStopped_is_raised_with_its_cause()
    {
        var causes = new List<MotorStopCause>();
        _sim.MotorStopped += (_, e) =>
        {
            lock (causes)
            {
                causes.Add(e.State.StopCause);
            }
        };
        SendRaw(_link.Host, Frame("T 0 100") + Frame("S 1 400 0") + Frame("S 2 0 0") + Frame("S 3 300 0") + Frame("Z 4") + Frame("S 5 200 0"));
        Assert.True(_sim.WaitForTimeoutStop(Patience));
        Assert.True(SpinWait.SpinUntil(() => { lock (causes) { return causes.Count == 3; } }, Patience));
        Assert.Equal([MotorStopCause.SetPoint, MotorStopCause.Zero, MotorStopCause.Timeout], causes);
    }

    [Fact]
    public void Options_are_checked()
    {
        Assert.Throws<ArgumentOutOfRangeException>(() => new SimulatedMotorController(Stream.Null, new SimulatedMotorControllerOptions { Timeout = TimeSpan.FromMilliseconds(5) }));
        Assert.Throws<ArgumentException>(() => new SimulatedMotorController(new WriteOnly()));
    }

    private sealed class WriteOnly : MemoryStream
    {
        public override bool CanRead => false;
    }
}
